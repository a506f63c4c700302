-- bench_table_sizes: the size on disk of every table and index of the tetto schema,
-- largest first (tables with their TOAST, indexes on their own).
-- No parameters.
-- Returns: name text, kind text ('table' | 'index'), bytes bigint
SELECT c.relname::text AS name,
       CASE c.relkind WHEN 'i' THEN 'index' ELSE 'table' END AS kind,
       CASE c.relkind WHEN 'i' THEN pg_relation_size(c.oid)
            ELSE pg_table_size(c.oid) END AS bytes
FROM pg_class c
JOIN pg_namespace n ON n.oid = c.relnamespace
WHERE n.nspname = 'tetto' AND c.relkind IN ('r', 'i')
ORDER BY bytes DESC, name
