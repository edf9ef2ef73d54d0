# The coordinator: one replica (it owns the RocksDB store) with a persistent volume, restarted in
# place by Kubernetes after a crash; it rebuilds its queues and jobs from the store and carries on.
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
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: lrod-coordinator
  labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
spec:
  serviceName: lrod-coordinator
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
  template:
    metadata:
      labels: {app.kubernetes.io/name: lrod, app.kubernetes.io/component: coordinator}
    spec:
      securityContext: {runAsUser: 10001, runAsGroup: 10001, fsGroup: 10001}
      # SIGTERM: stop leasing, finish the calls in flight (--grace-seconds), flush, exit 0.
      terminationGracePeriodSeconds: 30
      containers:
        - name: coordinator
          image: lrod:0.1.0
          command: ["lrod-coordinator", "--listen", "0.0.0.0:7070", "--data-dir", "/var/lib/lrod/data",
                    "--lease-seconds", "20", "--grace-seconds", "10"]
          ports:
            - name: grpc
              containerPort: 7070
          # The gRPC health service: SERVING once the store is open, NOT_SERVING from SIGTERM on.
          readinessProbe:
            grpc: {port: 7070}
            periodSeconds: 5
          livenessProbe:
            grpc: {port: 7070}
            initialDelaySeconds: 30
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
