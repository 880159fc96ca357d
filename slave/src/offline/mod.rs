//! The offline tools of the slave site: reading data sets, the SVD calibration that
//! `teleop-slave calibrate` runs and the tool identification of `teleop-slave identify`.
//!
//! - [`data`]: CSV tables with file/line/column errors; [`samples`]: their rows as each
//!   method's samples.
//! - [`calibration`], [`calibrate_cmd`]: seed 000 §III-C.
//! - [`methods`]: training each method; [`scores`]: the papers' error figures;
//!   [`table`]: the printed tables; [`sweep`]: seed 000 Table 1; [`identify_cmd`]: the
//!   command.

pub mod calibrate_cmd;
pub mod calibration;
pub mod data;
pub mod identify_cmd;
pub mod methods;
pub mod samples;
pub mod scores;
pub mod sweep;
pub mod table;
