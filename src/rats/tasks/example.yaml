# An example task file for the toy members (rosrun rats toy_member __name:=alpha / beta):
#   rats run $(rospack find rats)/tasks/example.yaml
task: example
description: serial, parallel, fallback, retry and a contract-net step on toy members
steps:
  - {name: sum, agent: alpha, action: add, params: {a: 1, b: 2, store: demo/sum}}
  - parallel:
      - {agent: alpha, action: sleep, params: {seconds: 0.2}}
      - {agent: beta, action: sleep, params: {seconds: 0.2}}
  - try: {agent: beta, action: fail}
    else: {agent: alpha, action: echo, params: {recovered: true, sum: {$ref: demo/sum}}}
  - retry: 3
    do: {agent: any, action: sleep, params: {seconds: 0.1}}
  - {name: last, agent: any, action: echo, params: {done: true}}
