# The coordinator: one replica (it owns the RocksDB store) with a persistent volume, restarted in
# place by Kubernetes after a crash; it rebuilds its queues and jobs from the store and carries on.
# What workers and clients call: lrod-coordinator:7070.
apiVersion: v1
kind: Service
metadata:
  name: lrod-coordinator
  labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
spec:
  selector: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
  ports:
    - name: grpc
      port: 7070
      targetPort: grpc
---
# The StatefulSet's governing Service (headless): the pod's stable DNS name.
apiVersion: v1
kind: Service
metadata:
  name: lrod-coordinator-pods
  labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
  ports:
    - name: grpc
      port: 7070
      targetPort: grpc
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: lrod-coordinator
  labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
spec:
  serviceName: lrod-coordinator-pods
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
  template:
    metadata:
      labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
    spec:
      # The store's files are re-owned only when the volume's root is not the group's already.
      securityContext: {runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001, fsGroupChangePolicy: OnRootMismatch}
      # SIGTERM: stop leasing, finish the calls in flight (--grace-seconds), flush, let a global
      # step in progress end (17 s for 40 minutes of one stream, BENCHMARKS.md), exit 0. Killed
      # past this period, nothing is lost: after the restart the step runs again.
      terminationGracePeriodSeconds: 120
      containers:
        - name: coordinator
          image: lrod:0.1.0
          command: ["lrod-coordinator", "--listen", "0.0.0.0:7070", "--data-dir", "/var/lib/lrod/data",
                    "--lease-seconds", "20", "--grace-seconds", "10"]
          ports:
            - name: grpc
              containerPort: 7070
          # The gRPC health service: SERVING once the store is open, NOT_SERVING from SIGTERM on.
          # Opening a large store (RocksDB's recovery) may take minutes: liveness waits for it.
          startupProbe:
            grpc: {port: 7070}
            periodSeconds: 5
            failureThreshold: 120
          readinessProbe:
            grpc: {port: 7070}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 7070}
            periodSeconds: 20
            failureThreshold: 3
          resources:
            requests: {cpu: "1", memory: 2Gi}
            limits: {memory: 8Gi}
          volumeMounts:
            - name: data
              mountPath: /var/lib/lrod/data
  volumeClaimTemplates:
    - metadata:
        name: data
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests: {storage: 100Gi}
