//! gaitlab: optimal cyclic gaits for a 3D flat-footed biped (paper: Tlalolini, Aoustin,
//! Chevallereau, "Modeling and optimal trajectory planning of a biped robot using Newton–Euler
//! formulation") and their validation in an independent physics engine (rapier).

pub mod batch;
pub mod dynamics;
pub mod gait;
pub mod ik;
pub mod io;
pub mod kinematics;
pub mod model;
pub mod optim;
pub mod plan;
pub mod plot;
pub mod scalar;
pub mod scenario;
pub mod sim;
pub mod sweep;
pub mod validate;
