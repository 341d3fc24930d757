//! Newmark integrators (placeholder).
