//! Depth-edge localization.
