#include "shearcell/core/contact_pass.hpp"

namespace shearcell {

ContactStats contact_pass(const ContactModel& model, const VerletList& nl, const Eigen::Matrix3Xd& x,
                          Eigen::Matrix3Xd& f, ContactBuffers& buf, int threads) {
    return with_law(model, [&](const auto& law) { return compute_contacts(law, nl, x, f, buf, threads); });
}

}  // namespace shearcell
