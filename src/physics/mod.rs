//! The physics of chapters 3 and 4, one module per thesis section. Pure functions of numbers:
//! no I/O, no FMI, no allocation.

pub mod bearing;
pub mod drag;
pub mod dynamics;
pub mod film;
pub mod lanes;
pub mod lubricant;
pub mod mesh;
