// Gives the pages of a buffer's part that will not be read again back to the system, while the
// buffer lives on: a buffered clip's input and output, released as its responses are sent, so
// that a call holds less and less of them. The released part reads as zeros afterwards.
#ifndef SMOOTHD_SERVER_RELEASE_PAGES_H_
#define SMOOTHD_SERVER_RELEASE_PAGES_H_

#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>

namespace smoothd::server {

// The whole pages within [begin, end) (madvise MADV_DONTNEED); those the range only touches stay.
inline void ReleasePages(const void* begin, const void* end) {
  static const uintptr_t page = static_cast<uintptr_t>(sysconf(_SC_PAGESIZE));
  const uintptr_t first = (reinterpret_cast<uintptr_t>(begin) + page - 1) / page * page;
  const uintptr_t last = reinterpret_cast<uintptr_t>(end) / page * page;
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_DONTNEED);
}

}  // namespace smoothd::server

#endif  // SMOOTHD_SERVER_RELEASE_PAGES_H_
