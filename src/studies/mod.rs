//! Studies that drive many runs: [`batch`] (ensembles of scenes and seeds), [`sweep`]
//! (derived scenes over field values) and [`accuracy`] (the ladder of solver settings
//! against a reference).

pub mod accuracy;
pub mod batch;
pub mod sweep;
