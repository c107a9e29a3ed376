# smoothd pods. Probes use Kubernetes' native gRPC probe against grpc.health.v1.Health
# (service "" = the whole server; smoothd also answers for "smoothd.v1.Smoothd").
#
# Termination: on delete the pod leaves the Service's endpoints while preStop sleeps 5s
# (so clients and kube-proxy stop sending new calls), then SIGTERM starts smoothd's drain:
# health NOT_SERVING, new calls UNAVAILABLE, calls under way get --drain_timeout=25s.
# terminationGracePeriodSeconds (35) covers preStop + drain with a margin before SIGKILL.
#
# Memory: --memory_budget is left unset, so smoothd takes 70% of its cgroup's memory limit,
# i.e. of resources.limits.memory below (2Gi: a budget of 1.4 GiB that the calls reserve from,
# gRPC's transport buffers of them included); the other 30%
# covers the process itself (~20 MiB idle) and allocator slack. Change the limit and the budget
# follows. The request equals the limit so that the node really has that memory: a pod
# scheduled on less could be OOM-killed inside its budget. Sizing: docs/operations.md.
#
# Metrics: Prometheus text on :9090/metrics (--metrics_listen), the port named "metrics", the
# prometheus.io/* annotations below for annotation-based scraping; servicemonitor.yaml (not in
# kustomization.yaml) for the Prometheus Operator instead.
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
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "9090"
        prometheus.io/path: /metrics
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
          # The project's version (CMakeLists.txt project(VERSION)): a tag that is never moved,
          # so a node's cached copy is the right one and IfNotPresent saves the pull.
          # kustomization.yaml's images: sets the registry (and the tag, kept equal).
          image: smoothd:0.1.0
          imagePullPolicy: IfNotPresent
          args:
            - --drain_timeout=25s
            - --max_concurrent_streams=128
            # No --memory_budget: 70% of the cgroup limit (resources.limits.memory).
            - --metrics_listen=0.0.0.0:9090
            # GOAWAY to a connection 5 minutes old (gRPC adds +-10% jitter), so that clients
            # re-resolve the headless Service and reach pods the HPA added. Calls under way on
            # it get the grace: every SmoothClip finishes; a StreamFilter stream still open
            # 30m after the GOAWAY is cut (the client sees UNAVAILABLE) and resumes on another
            # pod from its last resume token (StreamConfig.resume_every; the Python client
            # does it). If your stream clients cannot resume, set the grace to inf: streams
            # then stay where they are until they end. See docs/operations.md.
            - --max_connection_age=5m
            - --max_connection_age_grace=30m
          ports:
            - name: grpc
              containerPort: 50051
              protocol: TCP
            - name: metrics
              containerPort: 9090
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
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 2Gi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            runAsNonRoot: true
            capabilities:
              drop: ["ALL"]
