//! gaitlab: optimal cyclic gaits for a 3D flat-footed biped and their validation in rapier.
pub mod plot;
