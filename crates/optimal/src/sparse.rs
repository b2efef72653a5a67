//! The compressed-sparse-column matrix of the SQP's QP data, shared by both QP backends.
//!
//! Written here rather than taken from Clarabel so that the structured backend, the one the
//! runtime uses, builds without Clarabel (and the serde_json that Clarabel 0.11 always links);
//! the Clarabel backend copies the pattern into its own `CscMatrix` once and then reads `nzval`.

/// An `m x n` matrix in CSC form: column `c` holds entries `colptr[c]..colptr[c + 1]` of
/// `rowval` (row indices, ascending) and `nzval` (values).
#[derive(Clone, Debug, Default, PartialEq)]
pub(crate) struct Csc {
    /// Rows.
    pub m: usize,
    /// Columns.
    pub n: usize,
    /// Column starts, `n + 1` entries.
    pub colptr: Vec<usize>,
    /// Row index of each stored entry.
    pub rowval: Vec<usize>,
    /// Value of each stored entry.
    pub nzval: Vec<f64>,
}
