//! The application: what a user runs, built on the engine (`src/`) and the chapters. The command
//! line ([`cli`], one module per subcommand), run time against error ([`bench`]), the stress suite
//! ([`stress`]), charts and text ([`plot`]), image montages ([`figure`]) and the drawing of the
//! chapters' diagrams into PNG ([`draw`]). Nothing in the engine or the chapters uses it.

pub mod bench;
pub mod cli;
pub mod draw;
pub mod exercises;
pub mod figure;
pub mod plot;
pub mod stress;
