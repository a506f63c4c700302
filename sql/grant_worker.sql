-- grant_worker: the least a `tetto work` process needs: read the inputs, claim and
-- finish jobs, write results. No DDL, no writes to inputs. {role} is replaced by a
-- checked, quoted role name.
GRANT USAGE ON SCHEMA tetto TO {role};
GRANT SELECT ON tetto.settings, tetto.footprint, tetto.footprint_points, tetto.footprint_point_ref, tetto.point_file, tetto.dtm TO {role};
GRANT SELECT, UPDATE ON tetto.job TO {role};
GRANT SELECT, INSERT, UPDATE, DELETE ON tetto.building, tetto.surface TO {role};
GRANT USAGE ON SEQUENCE tetto.lease_token_seq TO {role};
GRANT USAGE ON ALL SEQUENCES IN SCHEMA tetto TO {role};
