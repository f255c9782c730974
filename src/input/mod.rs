//! Scenes in: the RON schema with the one copy of each field's doc and its defaults
//! ([`scene`]), its [`validate`]ion, the [`contact_load`] model that validation checks a
//! scene against, the commented [`template`] of `intruder new`, and scene [`fields`] named by their path
//! (for sweeps and ladders); numbers as messages write them ([`number`]); and the [`calibration`] of an experiment's camera, read by
//! `intruder import`.

pub mod calibration;
pub mod contact_load;
pub mod fields;
pub mod number;
pub mod scene;
pub mod template;
pub mod validate;
