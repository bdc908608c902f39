# expect: file is empty  # <- error
