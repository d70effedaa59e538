//! Report output: tables, CSV, JSON and SVG figures (under construction).
