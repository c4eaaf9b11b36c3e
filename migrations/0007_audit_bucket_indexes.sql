-- Version 7: the by-car and by-vertex audit indexes keyed first by the row's
-- bucket of 256 seqs (issue 15). An index on (car_id, seq) puts each new
-- row's entry on the page where that car's entries end, a different page for
-- every car in a commit, and each dirty page is 4 KiB more to write and
-- fsync; at 1,000 cars those two indexes were about half the grant latency
-- (bench/README.md). Keyed by (seq >> 8) first, a commit's entries land on
-- the last page or two of each index, as the table's own rows do. A query by
-- car or by vertex seeks once per bucket (SqliteAuditSource::ReadAudit),
-- which is about 4,000 seeks for a million rows. The seq, the rowid, ends
-- every entry, so a bucket's rows come back in seq order. Rows without a car
-- or a vertex have no entry.
DROP INDEX audit_by_car;
DROP INDEX audit_by_vertex;
CREATE INDEX audit_by_car_bucket    ON audit(seq >> 8, car_id)    WHERE car_id IS NOT NULL;
CREATE INDEX audit_by_vertex_bucket ON audit(seq >> 8, vertex_id) WHERE vertex_id IS NOT NULL;
