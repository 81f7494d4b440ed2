//! dycurv: the command-line program's library part (commands, run orchestration, output).
#![warn(missing_docs)]

pub mod commands;
pub mod error;
pub mod limits;
pub mod memory;
pub mod output;
pub mod simulation;
