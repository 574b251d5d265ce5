// Whether the AVX law pass runs (contact/wide_pass.hpp). Compiled for the
// portable target, like everything but wide_pass.cpp: the CPU is asked here.
#include "shearcell/contact/wide_pass.hpp"

#include <atomic>
#include <cstdlib>
#include <cstring>

namespace shearcell {
namespace {

bool cpu_has_avx() {
#if defined(SHEARCELL_WIDE_PASS)
    // GCC's and clang's test include the OS's support for the YMM state (XGETBV).
    return __builtin_cpu_supports("avx") != 0;
#else
    return false;
#endif
}

std::atomic<bool>& wide_switch() {
    static std::atomic<bool> on{[] {
        const char* off = std::getenv("SHEARCELL_NO_AVX");
        return cpu_has_avx() && !(off != nullptr && std::strcmp(off, "1") == 0);
    }()};
    return on;
}

}  // namespace

bool wide_pass_enabled() { return wide_switch().load(std::memory_order_relaxed); }

bool enable_wide_pass(bool on) { return wide_switch().exchange(on && cpu_has_avx()); }

const char* pair_pass_name() { return wide_pass_enabled() ? "AVX, 4 pairs" : "SSE2, 2 pairs"; }

}  // namespace shearcell
