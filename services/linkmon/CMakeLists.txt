# meshsense-linkmon: see its issue.
