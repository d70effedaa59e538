//! Optimisers: pattern search, Nelder–Mead, Clarabel refinement and least-squares calibration.
