# smoothd pods. Probes use Kubernetes' native gRPC probe against grpc.health.v1.Health
# (service "" = the whole server; smoothd also answers for "smoothd.v1.Smoothd").
#
# Termination: on delete the pod leaves the Service's endpoints while preStop sleeps 5s
# (so clients and kube-proxy stop sending new calls), then SIGTERM starts smoothd's drain:
# health NOT_SERVING, new calls UNAVAILABLE, calls under way get --drain_timeout=25s.
# terminationGracePeriodSeconds (35) covers preStop + drain with a margin before SIGKILL.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: smoothd
  labels:
    app.kubernetes.io/name: smoothd
    app.kubernetes.io/component: server
spec:
  # No replicas: the HorizontalPodAutoscaler (hpa.yaml) owns the count, and an apply that
  # set it would fight the HPA.
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: smoothd
  strategy:
    type: RollingUpdate
    rollingUpdate:
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: smoothd
        app.kubernetes.io/component: server
    spec:
      terminationGracePeriodSeconds: 35
      automountServiceAccountToken: false
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: smoothd
      containers:
        - name: smoothd
          image: smoothd:latest   # kustomization.yaml's images: sets the registry and tag
          imagePullPolicy: IfNotPresent
          args:
            - --drain_timeout=25s
            - --max_concurrent_streams=128
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
          startupProbe:
            grpc:
              port: 50051
            periodSeconds: 1
            failureThreshold: 30
          readinessProbe:
            grpc:
              port: 50051
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          livenessProbe:
            grpc:
              port: 50051
            periodSeconds: 10
            timeoutSeconds: 2
            failureThreshold: 3
          lifecycle:
            preStop:
              # The image has coreutils' sleep; the kubelet's sleep action (1.29+) would do too.
              exec:
                command: ["/bin/sleep", "5"]
          resources:
            requests:
              cpu: 250m
              memory: 128Mi
            limits:
              cpu: "2"
              memory: 1Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
