//! The database edge: connection, migrations, queue statements, loading inputs, storing models.
