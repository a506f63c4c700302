-- database_create: an empty database for a scratch run (`tetto demo`, the benches).
-- {name} is replaced by the quoted database name (identifiers cannot be parameters).
CREATE DATABASE {name}
