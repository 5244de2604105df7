//! The edge walk shared by the tilers.
