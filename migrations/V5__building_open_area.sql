-- tetto schema, version 5: the part of a footprint its solid leaves open.
--
-- The LoD2.2 selection can leave cells without roof where the footprint includes open
-- ground (a yard, a passage; ground returns inside the footprint). The solid then
-- stands on less than the footprint; this says how much less. Rows stored before this
-- migration have NULL.
ALTER TABLE tetto.building ADD COLUMN open_area double precision;
COMMENT ON COLUMN tetto.building.open_area IS 'footprint area the solid leaves without roof (open yards, passages with ground returns), m2; 0 when none';
