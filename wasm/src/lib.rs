//! The browser facade over the adversar core (grows with the page issue).

pub use adversar::Map;
