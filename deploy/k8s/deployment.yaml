# deploy/k8s/deployment.yaml - the stateless Understory replicas.
# Maps and recipes live in Redis (configmap.yaml: UNDERSTORY_STORE), so any
# pod serves any request; the HorizontalPodAutoscaler (hpa.yaml) sets the
# replica count between its bounds.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: understory
  labels:
    app.kubernetes.io/name: understory
    app.kubernetes.io/component: server
spec:
  # Initial count; the HPA owns it afterwards (minReplicas 3).
  replicas: 3
  revisionHistoryLimit: 5
  selector:
    matchLabels:
      app.kubernetes.io/name: understory
      app.kubernetes.io/component: server
  strategy:
    type: RollingUpdate
    rollingUpdate:
      # Never below the current capacity during a rollout.
      maxUnavailable: 0
      maxSurge: 1
  template:
    metadata:
      labels:
        app.kubernetes.io/name: understory
        app.kubernetes.io/component: server
      annotations:
        prometheus.io/scrape: "true"
        prometheus.io/port: "8080"
        prometheus.io/path: /metrics
    spec:
      # Graceful shutdown: on deletion the pod leaves the Service endpoints
      # while preStop sleeps 5 s (so kube-proxy and the proxies stop sending
      # new requests), then SIGTERM: the server stops accepting, finishes
      # requests in flight for up to UNDERSTORY_SHUTDOWN_TIMEOUT (10 s) and
      # exits. 5 + 10 s fits well inside the 30 s grace period.
      # No Service-link variables (UNDERSTORY_SERVICE_HOST...) in the env.
      enableServiceLinks: false
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 10001
        runAsGroup: 10001
        fsGroup: 10001
        seccompProfile:
          type: RuntimeDefault
      # Spread replicas over nodes when possible.
      topologySpreadConstraints:
        - maxSkew: 1
          topologyKey: kubernetes.io/hostname
          whenUnsatisfiable: ScheduleAnyway
          labelSelector:
            matchLabels:
              app.kubernetes.io/name: understory
              app.kubernetes.io/component: server
      containers:
        - name: understory
          image: understory
          imagePullPolicy: IfNotPresent
          # $(VAR) is expanded by Kubernetes from the environment below.
          args:
            - serve
            - --host=0.0.0.0
            - --port=8080
            - --data=/var/lib/understory
            - --store=$(UNDERSTORY_STORE)
            - --threads=$(UNDERSTORY_THREADS)
            - --cache-mb=$(UNDERSTORY_CACHE_MB)
            - --render-backend=$(UNDERSTORY_RENDER_BACKEND)
            - --render-threads=$(UNDERSTORY_RENDER_THREADS)
            - --max-maps=$(UNDERSTORY_MAX_MAPS)
            - --max-map-bytes=$(UNDERSTORY_MAX_MAP_BYTES)
            - --max-recipes=$(UNDERSTORY_MAX_RECIPES)
            - --connection-timeout=$(UNDERSTORY_CONNECTION_TIMEOUT)
            - --shutdown-timeout=$(UNDERSTORY_SHUTDOWN_TIMEOUT)
            - --web-root=/usr/share/understory/web
            - --vendor-root=/usr/share/understory/node_modules
          envFrom:
            - configMapRef:
                name: understory-config
          env:
            # Redis password, when the store needs one (optional Secret):
            #   kubectl create secret generic understory-redis --from-literal=password=...
            - name: UNDERSTORY_REDIS_PASSWORD
              valueFrom:
                secretKeyRef:
                  name: understory-redis
                  key: password
                  optional: true
            # On NVIDIA GPU nodes (with the NVIDIA device plugin): set
            # UNDERSTORY_RENDER_BACKEND=egl-device in the ConfigMap, add
            # `nvidia.com/gpu: 1` to the limits below, and keep these:
            - name: NVIDIA_DRIVER_CAPABILITIES
              value: graphics,compute,utility
          ports:
            - name: http
              containerPort: 8080
              protocol: TCP
          # Started: the port answers /healthz (generation needs no warm-up).
          startupProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 2
            failureThreshold: 30
          # Alive: the process answers at all. Kept lenient so a busy pod
          # (long renders) is not restarted.
          livenessProbe:
            httpGet:
              path: /healthz
              port: http
            periodSeconds: 10
            timeoutSeconds: 3
            failureThreshold: 3
          # Ready: the server can serve (store reachable, not shutting
          # down); a pod that is not ready gets no traffic from the Service.
          readinessProbe:
            httpGet:
              path: /readyz
              port: http
            periodSeconds: 5
            timeoutSeconds: 2
            failureThreshold: 2
          lifecycle:
            preStop:
              exec:
                command: ["sleep", "5"]
          resources:
            # The HPA's CPU target is a share of this request.
            requests:
              cpu: 500m
              memory: 384Mi
            # Memory: --cache-mb 256 plus working memory (scene generation,
            # renders, connection buffers).
            limits:
              cpu: "2"
              memory: 768Mi
          securityContext:
            allowPrivilegeEscalation: false
            readOnlyRootFilesystem: true
            capabilities:
              drop: ["ALL"]
          volumeMounts:
            - name: data
              mountPath: /var/lib/understory
            - name: tmp
              mountPath: /tmp
      volumes:
        # With the Redis store the data dir holds nothing durable.
        - name: data
          emptyDir: {}
        - name: tmp
          emptyDir:
            sizeLimit: 256Mi
