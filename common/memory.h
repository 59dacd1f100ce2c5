// Hints to the operating system about large buffers.
#pragma once

#include <cstddef>

namespace pm {

// Asks the kernel to back the 2 MiB-aligned interior of [data, data + bytes) with transparent huge
// pages. Call it on freshly reserved memory, before the first write: a 100 MB label map then
// takes ~50 page faults instead of ~25,000, each of them costly in a virtual machine. Only a
// hint: it does nothing for small buffers, where the kernel declines, or off Linux.
void advise_huge_pages(void* data, std::size_t bytes);

}  // namespace pm
