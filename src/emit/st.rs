//! Structured Text. Filled in by its own change.
