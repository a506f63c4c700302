//! cityjson
