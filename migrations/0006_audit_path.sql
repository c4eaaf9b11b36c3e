-- Version 6: the path an audit row is about, as a column (issue 19): a
-- request's or a grant's whole path, the part a cut or a stop leaves, as
-- "1,6,10". Older rows keep NULL and say "path=" in their detail; their
-- hashes do not cover a path, so they verify as they did
-- (server/audit/audit_chain.h).
ALTER TABLE audit ADD COLUMN path TEXT CHECK (path IS NULL OR path <> '');
