-- Version 2 (as migrations/0002_audit_indexes.sql): indexes for the
-- operators' audit queries (by car, by vertex, by kind, by time) and for the
-- holds of one car.
CREATE INDEX audit_by_car    ON audit(car_id, seq);
CREATE INDEX audit_by_vertex ON audit(vertex_id, seq);
CREATE INDEX audit_by_kind   ON audit(kind, seq);
CREATE INDEX audit_by_time   ON audit(at_ms);
CREATE INDEX holds_by_holder ON holds(holder);
