//! Integration tests of the `model` crate: the shipped URDF, FK/IK and malformed URDFs.

mod ik;
mod load;
