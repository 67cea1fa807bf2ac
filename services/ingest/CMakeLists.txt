# meshsense-ingest: see its issue.
