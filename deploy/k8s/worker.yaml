# Workers: stateless, as many as the cluster has cores for (`kubectl scale deployment/lrod-worker
# --replicas=N`). Each keeps going while the coordinator restarts.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: lrod-worker
  labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: worker}
spec:
  replicas: 2
  selector:
    matchLabels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: worker}
  template:
    metadata:
      labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: worker}
    spec:
      securityContext: {runAsUser: 10001, runAsGroup: 10001}
      # SIGTERM: finish the tasks in hand, then exit; a task is one sequence (seconds to a
      # minute). A worker killed anyway loses only its lease, which expires and is leased again.
      terminationGracePeriodSeconds: 300
      containers:
        - name: worker
          image: lrod:0.1.0
          command: ["lrod-worker", "--coordinator", "lrod-coordinator:7070", "--threads", "2"]
          resources:
            requests: {cpu: "2", memory: 2Gi}
            limits: {memory: 4Gi}
