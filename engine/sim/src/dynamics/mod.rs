//! Rigid-body dynamics of a serial arm (being written).
