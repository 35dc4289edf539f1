//! The 500 Hz HFVC executor (work in progress).
