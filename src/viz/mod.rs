//! Pictures: charts with labelled axes ([`chart`]), time-series plots of a
//! run ([`series`]) and renders of its frames ([`render`]), all in the
//! bundled font ([`font`]).

pub mod chart;
pub mod font;
pub mod render;
