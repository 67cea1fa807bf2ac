# receiver line parsing (issue 5).
