#pragma once
/// @file core/memory.hpp
/// Process-wide allocator setting for programs that solve repeatedly (the CLI, the viewer, the
/// benchmarks and the validation report call it at startup; the library itself never does).

namespace softmanip {

/// Makes glibc's malloc keep freed memory in the process: blocks below 32 MB come from the heap
/// instead of their own memory mapping, and the heap's top is returned to the kernel only beyond
/// 512 MB free. By default glibc maps every block of ≥ 128 KB (adaptively more) separately and
/// unmaps it when freed, so an allocation that recurs every iteration — a dense Jacobian, a block
/// of right-hand sides, an Eigen temporary — pays its page faults anew each time: ≈ 20 µs per
/// 4 KB page on the development machine (measured on the 10k bar's live-IK frames: 9 652 vs
/// 6 596 minor faults, mean frame 12.4 vs 9.7 ms over four runs each). The price is memory that
/// stays reserved after a large solve. Returns false where the setting is unavailable (not glibc).
bool keep_freed_memory();

} // namespace softmanip
