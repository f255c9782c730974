//! What a run leaves behind, every file written by the one [`atomic`] writer: the
//! [`run_folder`] (written atomically, read back with consistency checks), the
//! [`sweep_record`] that describes a sweep's folder, the checksummed envelope of the saved
//! states ([`sealed`]: checkpoints, the packing cache), and the one [`progress`] bar factory.

pub mod atomic;
pub mod contacts;
pub mod progress;
pub mod record_error;
pub mod run_folder;
pub mod run_record;
pub mod sealed;
pub mod sweep_record;
