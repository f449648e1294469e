//! The simulator's HTML report (to be written).
