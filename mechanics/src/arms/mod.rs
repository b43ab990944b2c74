//! Closed forms of the textbook arms (§3 position, §4 velocity, §6.3 Lagrange):
//! the equations of the book made executable, one file per arm.

pub mod planar_rr;

pub use planar_rr::PlanarRr;
