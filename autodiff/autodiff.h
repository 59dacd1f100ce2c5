// The whole engine: tape, tensors and every op.
#pragma once

#include "autodiff/ops_elementwise.h"
#include "autodiff/ops_index.h"
#include "autodiff/ops_matrix.h"
#include "autodiff/ops_nn.h"
#include "autodiff/ops_reduce.h"
#include "autodiff/ops_rows.h"
#include "autodiff/tape.h"
