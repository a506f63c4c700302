//! Validation of solids with val3dity's error numbers.
