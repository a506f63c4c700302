-- tetto schema, version 4: DTM tiles and packed points are stored uncompressed.
--
-- Both barely compress (float heights: pglz saved nothing; packed millimetre points:
-- 18 %), yet compressing them was the largest single cost of an import (pglz_compress:
-- 30 % of the machine's time importing a DTM, 15 % importing points), and every worker
-- load paid for decompressing the points again. EXTERNAL keeps them out of line without
-- compression; rows written before this migration keep their old form and read as before.
ALTER TABLE tetto.dtm ALTER COLUMN rast SET STORAGE EXTERNAL;
ALTER TABLE tetto.footprint_points ALTER COLUMN data SET STORAGE EXTERNAL;
