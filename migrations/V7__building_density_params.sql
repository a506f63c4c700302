-- tetto schema, version 7: the density-scaled thresholds each building was made with.
--
-- The minimum plane support, the line stage's point spacing and the selection's
-- boundary cost scale with the building's measured roof point density (MEDUSA); this
-- records the values one building used, as JSON: density (points per m2),
-- plane_min_points, line_spacing_m, boundary_cost_per_m and plane_epsilon_m (not
-- scaled). Rows stored before this migration have NULL.
ALTER TABLE tetto.building ADD COLUMN density_params jsonb;
COMMENT ON COLUMN tetto.building.density_params IS 'the density-scaled reconstruction thresholds this building used: density (pts/m2), plane_min_points, line_spacing_m, boundary_cost_per_m, plane_epsilon_m';
