# expect: expected a text, got [[
id: bad_example
title: t
scenario:
  duration: 1 s
requirements:
  - id: up
    text: upright
    always:
      signal: [&y0 [p, p], &y1 [*y0, *y0], &y2 [*y1, *y1], &y3 [*y2, *y2], &y4 [*y3, *y3], &y5 [*y4, *y4], &y6 [*y5, *y5], &y7 [*y6, *y6], &y8 [*y7, *y7], &y9 [*y8, *y8], &y10 [*y9, *y9], &y11 [*y10, *y10], &y12 [*y11, *y11]]  # <- error
      below: 1 m
