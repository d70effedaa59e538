//! Figures as SVG, drawn by the workspace crate `plot` (its crate docs give the API, the
//! defaults and why it is not plotters); re-exported here so that report users name one path.
//!
//! The study's [`TimeHistory`] is a [`Signals`] source, so [`Series::from_history`] and
//! [`Plot::from_history`] draw its signals by name; an unknown name is a
//! [`FigureError::UnknownSignal`] listing the names there are (or the nearest ones).

pub use plot::{
    Colour, ColourMap, Dash, FigureError, HeatMap, LegendPosition, Marker, Orientation, Plot,
    RefLine, Scale, Series, SeriesStyle, Signals,
};

use super::TimeHistory;

impl Signals for TimeHistory {
    fn time(&self) -> &[f64] {
        self.t()
    }

    fn signal_named(&self, name: &str) -> Result<&[f64], String> {
        self.signal(name)
            .ok_or_else(|| crate::params_io::unknown_name_message("signal", name, &self.names()))
    }
}
