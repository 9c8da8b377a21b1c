# expect: line 3, column 15: invalid YAML: mapping values are not allowed here
vehicles:
  vessel: kind: vessel_diagonal
