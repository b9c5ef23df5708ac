#pragma once
// Process-wide heap policy for a long-running, frame-rate loop.
//
// glibc maps every large block (above its adaptive mmap threshold) fresh from the kernel and
// returns it on free, and trims the heap top when more than twice that threshold is free. A
// pipeline that allocates and frees the same multi-megabyte buffers each frame (OpenCV
// pyramids and flow fields, LibTorch activations) then page-faults on every page of them
// again and again. On the virtual machines we measure on, one 4 KiB page fault costs ~11 us:
// 16 ms for a fresh 6 MB buffer, against 0.02 ms when the heap memory is reused.
namespace gvio {

// Raises glibc's mmap threshold to its maximum (32 MiB) and stops heap trimming, so freed
// memory stays in the process for the next frame. The peak heap is kept (not returned to the
// OS until exit). Idempotent; does nothing where the C library is not glibc, and under
// sanitizers (which replace malloc). Returns whether the policy is in effect.
bool keepFreedMemoryForReuse();

}  // namespace gvio
