//! What a run leaves behind, every file written by the one [`atomic`] writer: the [`run_folder`] (written atomically, read back with
//! consistency checks), and the [`sweep_record`] that describes a sweep's folder.

pub mod atomic;
pub mod run_folder;
pub mod sweep_record;
