// Study quasistatic: not written yet (see notes/validation/README.md for the plan).
#include "study.hpp"

namespace shearcell::validation {

StudyResult study_quasistatic(const StudyContext&) {
    StudyResult r;
    r.markdown = "Not implemented yet: this study has no runs, so it reports nothing.\n";
    r.check("study implemented", 0.0, 1.0, 1.0, "1", "a study that does not run cannot pass");
    return r;
}

}  // namespace shearcell::validation
