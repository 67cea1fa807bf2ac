# meshsense-sim: see its issue.
