-- settings_present: whether the tetto schema has been migrated. No parameters.
-- Returns present boolean.
SELECT to_regclass('tetto.settings') IS NOT NULL AS present
