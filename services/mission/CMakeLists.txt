# meshsense-mission: see its issue.
