//! TODO(helper): ply writer.
