//! Closed forms of the textbook arms (§3 position, §4 velocity, §6.3 Lagrange):
//! the equations of the book made executable, one file per arm.

pub mod one_link;
pub mod planar_pp;
pub mod planar_rp;
pub mod planar_rr;

pub use one_link::OneLink;
pub use planar_pp::PlanarPp;
pub use planar_rp::PlanarRp;
pub use planar_rr::PlanarRr;
