// Index-driven ops: gathers, scatters and segment reductions. Index arrays are plain data (the
// structure step, off the tape); the tape keeps its own copy, so the caller's array may change
// after the call. Every index is checked against its range and a bad one throws ShapeError.
//
// Segments: `segment[r]` in [0, num_segments) assigns row r to a segment (a point cloud of a
// batch, the neighbours of a vertex...). Rows of one segment need not be contiguous. Within a
// segment, rows are always combined in increasing row order (deterministic).
#pragma once

#include "autodiff/tape.h"

namespace pm::ad {

// out[i] = a[index[i]]: |index| x C.
template <class T> Tensor<T> gather_rows(const Tensor<T>& a, IndexSpan index);
// out[index[i]] += a[i]: num_rows x C; |index| == rows(a).
template <class T> Tensor<T> scatter_add_rows(const Tensor<T>& a, IndexSpan index, Index num_rows);

// num_segments x C. Empty segments give 0 rows (sum, mean and max alike).
template <class T> Tensor<T> segment_sum(const Tensor<T>& a, IndexSpan segment, Index num_segments);
template <class T> Tensor<T> segment_mean(const Tensor<T>& a, IndexSpan segment, Index num_segments);
// Column-wise maximum per segment; the gradient goes to the first row attaining it.
template <class T> Tensor<T> segment_max(const Tensor<T>& a, IndexSpan segment, Index num_segments);
// Column-wise softmax over the rows of each segment: R x C, each segment's column sums to 1.
template <class T> Tensor<T> segment_softmax(const Tensor<T>& a, IndexSpan segment, Index num_segments);

}  // namespace pm::ad
