//! Structured Text reference interpreter. Filled in by its own change.
