#pragma once
// The contact pass (contact/pair_loop.hpp) for whichever law a ContactModel
// holds. The engine and FIRE call it; it is compiled in a file of its own
// (src/core/contact_pass.cpp), so the pass's machine code, and the speed its
// loops' placement gives, do not move when the engine's code changes (an
// edit of Engine::step once cost the one-thread contact pass 3 %).
#include "shearcell/contact/pair_loop.hpp"
#include "shearcell/core/contact_model.hpp"

namespace shearcell {

ContactStats contact_pass(const ContactModel& model, const VerletList& nl, const Eigen::Matrix3Xd& x,
                          Eigen::Matrix3Xd& f, ContactBuffers& buf, int threads);

}  // namespace shearcell
