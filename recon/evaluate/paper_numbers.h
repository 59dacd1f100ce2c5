// The paper's own numbers (Wang, Li et al., Tables 1-3), printed beside ours in tables.md where
// the quantities are comparable, always marked as the paper's. Copied as printed: mean (95% CI)
// and the paired-t p-value column. Their reference is not ours: the paper measures CD and DSC
// against its "optimised geometric reference" on a private cohort, we against the true surfaces
// of phantoms; its Table 3 pools its test organs.
#pragma once

#include <string>
#include <vector>

namespace pm::eval::paper {

struct Cell {
  const char* value;  // "0.0055 (0.0048–0.0062)", stars as printed
  const char* p;      // "<0.01", "0.772", "--"
};

// Table 1, the proposed model (network) only: the other rows are image-based networks we do not run.
struct Table1Row {
  const char* organ;
  Cell cd, dsc;
};
const std::vector<Table1Row>& table1_ours();

// Table 2 (stage-1 outputs): 1DConv and GeoConv per organ.
struct Table2Row {
  const char* organ;
  const char* method;  // "1DConv" or "GeoConv"
  Cell cd, dsc, elc, nc, ls;
};
const std::vector<Table2Row>& table2();

// Table 3: lowest element-wise value and mean of the 10 worst elements.
struct Table3Row {
  const char* statistic;  // "lowest" or "worst10"
  const char* method;     // "Laplacian", "Humphrey", "Taubin", "Ours"
  Cell sicn, sige, gamma;
};
const std::vector<Table3Row>& table3();

}  // namespace pm::eval::paper
