#pragma once

namespace batchirl {

// Keeps memory that training frees inside the process instead of handing it back to the kernel
// (glibc: no trimming, large blocks from the heap rather than fresh mappings). A training step
// frees and allocates the same activation matrices again and again as batch shapes alternate
// (a learner's batch, its evaluation pass, a penalty's interpolates), and each returned block
// costs page faults when it comes back: about a third of a ValueDICE run on LunarLander (73 → 48 s
// with this, nothing else changed). Changes no number. Called first thing by the command line (not
// by the Python module: an import should not retune its host process); a no-op elsewhere than
// glibc.
void keep_freed_memory();

}  // namespace batchirl
