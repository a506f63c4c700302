//! Pure LoD2.2 reconstruction: footprint + points + ground in, solid out. No I/O, no async, no database types.
