# meshsense-fusion: see its issue.
