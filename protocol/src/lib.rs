//! Wire types, service names and file formats. Filled in by the bus issue.
