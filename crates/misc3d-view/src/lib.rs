//! misc3d viewer (in progress).
