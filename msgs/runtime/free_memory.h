// Giving a node's freed memory back to the system.
//
// glibc serves blocks of at least its mmap threshold (128 KiB) with a mapping of their own,
// returned to the system when freed, and the rest from the heap, which it gives back on its own
// only from the top. But freeing a mapped block raises the threshold to that block's size, so
// after the first stream ends, the megabytes every new stream allocates (MuJoCo data, tensors,
// histories) come from the heap, and what they leave free in its middle stays resident, touched
// again by the next allocations that land there: a long-running node's memory then follows the
// most it ever held, not what it holds.
#pragma once

namespace kinema::msgs {

// Fixes the mmap threshold at glibc's starting 128 KiB: large blocks are mapped on their own and
// given back when freed. For nodes whose large blocks come and go with streams (sim, retarget);
// call it once, before the node starts serving streams.
void ReturnLargeBlocksWhenFreed();

// Returns the heap's free pages to the system (the small blocks' leftovers). Nodes call it when a
// stream ends. It walks the free blocks, cheap next to a stream's life; without glibc neither
// function does anything.
void ReturnFreeMemory();

}  // namespace kinema::msgs
