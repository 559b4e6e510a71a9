# Nobody touches the handle: the machine must stay put (gravity compensated), W must decay.
/**:
  ros__parameters:
    loop:
      duration: 2.0
      controller: passive
    scenario:
      name: hold
      description: no operator force; the arm holds its pose
      initial:
        theta: 0.0
        x: 0.65
      operator:
        model: none
