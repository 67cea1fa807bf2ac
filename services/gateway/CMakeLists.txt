# meshsense-gateway: see its issue.
