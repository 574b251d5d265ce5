// Which lanes the law pass uses (contact/wide_pass.hpp). Compiled for the
// portable target, like everything but wide_pass.cpp and wide_pass512.cpp: the
// CPU is asked here.
#include "shearcell/contact/wide_pass.hpp"

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstring>

namespace shearcell {
namespace {

// GCC's and clang's tests include the OS's support for the registers' state (XGETBV).
int cpu_lanes() {
#if defined(SHEARCELL_WIDE_PASS512)
    if (__builtin_cpu_supports("avx512f") != 0) return 8;
#endif
#if defined(SHEARCELL_WIDE_PASS)
    if (__builtin_cpu_supports("avx") != 0) return 4;
#endif
    return 2;
}

bool set(const char* name) {
    const char* v = std::getenv(name);
    return v != nullptr && std::strcmp(v, "1") == 0;
}

std::atomic<int>& lanes() {
    static std::atomic<int> on{[] {
        int n = cpu_lanes();
        if (set("SHEARCELL_NO_AVX512")) n = std::min(n, 4);
        if (set("SHEARCELL_NO_AVX")) n = 2;
        return n;
    }()};
    return on;
}

}  // namespace

int pair_pass_lanes() { return lanes().load(std::memory_order_relaxed); }

int set_pair_pass_lanes(int n) { return lanes().exchange(std::clamp(std::min(n, cpu_lanes()), 2, 8)); }

const char* pair_pass_name() {
    switch (pair_pass_lanes()) {
        case 8: return "AVX-512, 8 pairs";
        case 4: return "AVX, 4 pairs";
        default: return "SSE2, 2 pairs";
    }
}

}  // namespace shearcell
